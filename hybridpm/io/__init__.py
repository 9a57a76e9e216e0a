"""Files: the ``.ikd`` format (:mod:`.ikd`) and the bounded recording (:mod:`.recording`)."""
