# expect: host
scenario: paper4
host: "127.0.0.1; rm -rf /"
