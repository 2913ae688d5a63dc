# expect: alias
wrench: &w /ft
odom: *w
