# expect: 'rate_hz' is given twice
scenario: paper4
rate_hz: 50
rate_hz: 100
