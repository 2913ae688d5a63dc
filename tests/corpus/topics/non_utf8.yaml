# expect: UTF-8
wrench: /café
