# expect: topics.wrenchh: unknown key
scenario: paper4
<<: {rate_hz: 50, frames: {map: map}}
topics:
  <<: {wrench: /ft}
  wrenchh: /x
