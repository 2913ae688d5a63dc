# expect: UTF-8
scenario: café
