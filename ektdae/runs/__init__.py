"""Runs over many points: the job runner (store, resume, locks, local or Dask) and ektdae.sweep."""
