"""System layer of the entry script: bootstrap, launch, record, replay, view, study, bench."""
