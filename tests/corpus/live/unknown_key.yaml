# expect: unknown
scenario: paper4
rate: 100
