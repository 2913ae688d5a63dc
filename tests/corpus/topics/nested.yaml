# expect: odom
odom: {topic: /odom}
