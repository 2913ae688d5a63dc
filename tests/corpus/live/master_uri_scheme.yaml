# expect: master_uri
master_uri: "ftp://127.0.0.1:11311"
