# cocarry play paper1 --script examples/play/paper1-against.yaml
# The player drags the bar back, against the robot's task, for 6 s, then lets it lead.
events:
  - {t: 1.0, pull: [-0.3, 0.0]}
  - {t: 7.0, release: true}
  - {t: 40.0, key: escape}
