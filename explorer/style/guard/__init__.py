"""The guard of a translation: per channel, how much of the model, the input, the offset
and statistics mapping to trust (:mod:`~explorer.style.guard.blend`,
:mod:`~explorer.style.guard.weights`), fitted by leaving training pairs out
(:mod:`~explorer.style.guard.validation`, which receives the function that fits a left-out
model) and how unlike the training pairs an input is (:mod:`~explorer.style.guard.novelty`)."""
