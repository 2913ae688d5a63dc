# expect: use_map_topic
scenario: paper4
use_map_topic: maybe
