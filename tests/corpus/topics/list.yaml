# expect: must be a mapping
- /ft
- /odom
