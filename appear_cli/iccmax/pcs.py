"""Former home of :mod:`appear_cli.iccmax.cmm.pcs` (issue #17 item 2), now an alias of it.

This name is the same module object (it replaces itself in ``sys.modules``), so ``import
appear_cli.iccmax.pcs``, its private names and monkeypatching all keep working.
"""

import sys

from appear_cli.iccmax.cmm import pcs as _module

sys.modules[__name__] = _module
