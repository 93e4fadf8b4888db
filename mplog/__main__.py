from mplog.cli import main

main()
