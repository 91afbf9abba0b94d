from idiotypic_robot.cli.main import main

raise SystemExit(main())
