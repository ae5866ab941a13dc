"""The experiments of the paper and the textbook tests, built on the engine: the indentation
study (Párraga Quiroga et al. 2017, Sec. 2.3) and its report, confined and unconfined compression.
Nothing in the engine imports this package."""
