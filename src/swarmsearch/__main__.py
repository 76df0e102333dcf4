from swarmsearch.cli.main import main

raise SystemExit(main())
