# The job store (filled in by the store implementation).
