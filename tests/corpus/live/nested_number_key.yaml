# expect: topics.1: the key 1 is a number
topics: {1: /x}
