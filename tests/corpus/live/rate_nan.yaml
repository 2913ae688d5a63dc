# expect: Input should be a finite number
scenario: paper4
rate_hz: .nan
