# expect: the key 1 is a number
1: 2
