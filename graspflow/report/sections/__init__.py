"""One module per report section; each builds a :class:`~graspflow.report.model.Section` from the artifacts."""
