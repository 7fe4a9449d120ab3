"""Safety campaigns (`drake-brake campaign`): random scenarios from a seed (generate.py), run
over a grid of controllers × predictors × imperfections (grid.py), serially or on Dask
(execute.py), one JSON line per run (store.py), a table, a plot and reproducers (table.py)."""
