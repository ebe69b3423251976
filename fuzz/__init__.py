"""Coverage-guided fuzzing of the decoders that read untrusted bytes (``make soak``).

Each target module holds ``check(data)``: it runs one input through its decoder and raises
AssertionError when a documented guarantee fails (an exception other than the decoder's
documented errors escapes as itself). ``python -m fuzz TARGET`` runs it under atheris;
tests/test_fuzz_corpus.py replays the kept corpus (tests/corpus/TARGET/) in ``make test``.
"""
