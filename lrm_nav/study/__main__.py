from lrm_nav.study.cli import main

raise SystemExit(main())
