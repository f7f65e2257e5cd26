"""The parts of a run across processes (:func:`hil.orchestrate.run_processes` puts them in
order): ``supervision`` spawns, watches and stops the children, ``transport_args`` says what
each transport needs on their command lines, ``collection`` reads their records back."""
