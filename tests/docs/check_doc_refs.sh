#!/bin/sh
# Fails if a source file or a doc cites something a clone of cavemap does not have: the design
# and protocol notes that lived outside the repository (the notes folder beside the project,
# its reference/*.md, DESIGN.md, style.md, mapping-anchors.md and their "§N" sections). What the code relies on is in docs/
# (docs/protocols/ for the wire and file formats, docs/method.md for the mapping method), and
# comments cite those pages by path. Usage: check_doc_refs.sh SOURCE_DIR
set -eu
root=${1:?usage: check_doc_refs.sh SOURCE_DIR}
cd "$root"

# The old names are allowed only as paths inside the repository (docs/protocols/seanet.md,
# protocols/mcap.md, docs/gps-tether.md, docs/method.md) or as a page name in backticks
# (README's list of docs/ pages).
# The notes folder's name is put together here so that this file does not cite it itself.
notes="shar""ed"
outside='(\.\./'"$notes"'|'"$notes"'/(reference|DESIGN)|reference/[A-Za-z0-9_-]+\.md|DESIGN\.md|style\.md|mapping-anchors|(^|[^A-Za-z0-9_-])anchors §|(^|[^/`A-Za-z0-9_-])(seanet|videoray|mcap|gps-tether|method)\.md)'

found=$(grep -rnE "$outside" \
  --include='*.cpp' --include='*.hpp' --include='*.h' --include='*.md' --include='*.txt' \
  --include='*.sh' --include='*.json' --include='*.js' --include='*.mjs' --include='*.html' \
  --include='*.cmake' --include='*.in' --include='*.py' \
  --exclude-dir='build*' --exclude-dir=node_modules --exclude-dir=.git \
  . | grep -v '^\./tests/docs/check_doc_refs\.sh:' || true)

if [ -n "$found" ]; then
  echo "these lines cite files that are not in the repository; cite docs/ instead" >&2
  echo "(docs/protocols/*.md, docs/method.md, docs/architecture.md):" >&2
  echo "$found" >&2
  exit 1
fi
echo "check_doc_refs: no citation of files outside the repository"
