"""Post-processing of both model families: DTE metrics and peaks of NL-ROM runs, spectrograms,
encoder measurements, figures."""
