# expect: mapping
- scenario: paper4
