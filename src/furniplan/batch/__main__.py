import sys

from furniplan.cli.batch import batch_main

sys.exit(batch_main())
