"""The reports on the thesis: ``hil reproduce`` (:mod:`hil.reports.reproduce`: its printed numbers
recomputed from the tables) and ``hil compare`` (:mod:`hil.reports.compare`: its comparisons
flown on the full model), the printed numbers they compare with (:mod:`hil.reports.thesis`) and
the splicing of their tables into docs/reproduction.md (:mod:`hil.reports.docsplice`)."""
