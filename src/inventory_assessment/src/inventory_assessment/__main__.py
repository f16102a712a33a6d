"""`python -m inventory_assessment ...` runs the inventory-assessment command."""
import sys

from inventory_assessment.cli import main

sys.exit(main())
