# cocarry play paper4 --script examples/play/paper4-route-not-allowed.yaml
# The player sees the sign (as volunteer1 does at about 1 s) and presses
# "route not allowed" (button 3) a second later; the robot replans round the other side.
events:
  - {t: 2.0, key: "3"}
