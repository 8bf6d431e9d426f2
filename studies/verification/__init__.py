"""Studies that verify the solver and the package's defaults, each also a command of
``python -m studies`` (:data:`studies.cli.FORWARDED`): the accuracy study (error against
run time), the stability suite and its crushing-phase family, the Brazilian disc, the
cohesive penalties, the defaults, the reference runs the restructuring is held to, and the
numpy twin of the step driver."""
