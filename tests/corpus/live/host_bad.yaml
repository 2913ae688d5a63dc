# expect: host
scenario: paper4
host: 'my host; rm -rf /'
