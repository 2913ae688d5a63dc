from cocarry.cli import main

main()
