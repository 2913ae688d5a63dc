# expect: wrench
wrench: ''
