# expect: its port is not a number from 0 to 65535
master_uri: "http://localhost:99999"
