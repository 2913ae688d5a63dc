# expect: rate_hz
scenario: paper4
rate_hz: 1.0e9
