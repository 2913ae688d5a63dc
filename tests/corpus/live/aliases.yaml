# expect: alias
scenario: &s paper4
other: *s
