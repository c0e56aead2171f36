from lrm_nav.demo.cli import main

raise SystemExit(main())
