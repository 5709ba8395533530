import sys

from handsearch.cli import main

sys.exit(main())
