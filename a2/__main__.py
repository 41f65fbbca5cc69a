import sys

from a2.cli import main

sys.exit(main())
