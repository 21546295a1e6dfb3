"""The report of every table and figure (``novelty-pursuit report``)."""
