# expect: unknown topic name
wrench: /ft
odometry: /odom
