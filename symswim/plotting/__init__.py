"""Figures of symswim. Matplotlib is imported lazily, with the headless Agg backend; nothing
is written unless a path is given. One module per topic; shared style in :mod:`.style`."""
