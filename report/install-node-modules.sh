#!/usr/bin/env bash
# Installs report/node_modules exactly as package-lock.json pins them (`npm ci`), once: skipped
# when node_modules already matches package.json and the lock file (a stamp holds their hash), so
# builds and tests work offline after the first install. Serialised with flock, since several
# build folders and tests may call it at the same time.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
stamp=node_modules/.vservo-lock.sha256
want="$(cat package.json package-lock.json | sha256sum | cut -d' ' -f1)"
exec 9<package-lock.json
flock 9
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then exit 0; fi
echo "report: npm ci (report/package-lock.json)"
npm ci --no-audit --no-fund --loglevel=error
echo "$want" > "$stamp"
