# Golden tests: recorded input -> `cavemap decode` -> JSON lines compared with the expected
# output (tests/golden/data/<family>/<case>.raw + <case>.expected.jsonl). See golden/README.md.
