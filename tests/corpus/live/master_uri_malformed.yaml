# expect: is not a URI like http://127.0.0.1:11311
master_uri: "http//localhost"
