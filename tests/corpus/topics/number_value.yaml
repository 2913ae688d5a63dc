# expect: wrench
wrench: 5
