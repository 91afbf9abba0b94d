"""`.venv/bin/python -m idiotypic_robot.docs [--check]`: see the package's docstring."""

import sys

from idiotypic_robot.docs import main

sys.exit(main())
