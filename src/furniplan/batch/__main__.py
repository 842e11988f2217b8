import sys

from furniplan.batch.command import main

sys.exit(main())
