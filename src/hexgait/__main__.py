from hexgait.cli import main

raise SystemExit(main())
