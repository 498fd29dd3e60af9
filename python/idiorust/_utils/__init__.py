"""Small helpers with no idiorust concept of their own: files and paths (:mod:`.files`),
progress lines (:mod:`.progress`), Markdown tables (:mod:`.markdown`) and closing helpers
(:mod:`.closing`). Private: import the submodules.
"""

from __future__ import annotations
