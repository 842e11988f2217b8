import sys

from furniplan.cli.batch import main

sys.exit(main())
