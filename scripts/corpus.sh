#!/bin/sh
# scripts/corpus.sh — build the real-component corpus at test time: fetch the Debian packages
# listed in tests/data/real/PROVENANCE (apt-get download, into build-corpus/debs unless
# already there or in /var/cache/apt/archives or $SVAM_CORPUS_DEBS), extract only the listed
# files into build-corpus/extracted/<package>/<path>, and check every sha256.
# Nothing is committed or redistributed; build-corpus/ is ignored by git.
# Usage: scripts/corpus.sh            Exit: 0 corpus ready, 1 a package could not be had
# or a file is missing or differs (the message says which; the tests then skip).
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
prov="$root/tests/data/real/PROVENANCE"
out="$root/build-corpus"
debs="$out/debs"
mkdir -p "$debs" "$out/extracted" || exit 1
rm -f "$out/READY"

fields() { # the PROVENANCE records: id|package|version|path|sha256
    grep -v '^#' "$prov" | grep -v '^[[:space:]]*$' |
        awk -F' [|] ' '{print $1 "|" $2 "|" $3 "|" $4 "|" $5}'
}

find_deb() { # $1 package, $2 version: prints the .deb's path, fetching it when missing
    name="$1_$(printf %s "$2" | sed 's/^[0-9]*://')_all.deb"
    for d in "${SVAM_CORPUS_DEBS:-}" "$debs" /var/cache/apt/archives; do
        for f in "$d/$name" "$d/$(printf %s "$name" | sed 's/_all/_amd64/')"; do
            [ -n "$d" ] && [ -f "$f" ] && { echo "$f"; return 0; }
        done
    done
    # arch-dependent packages (prusa-slicer) have their own file names
    found=$(ls "$debs/$1_"*.deb 2>/dev/null | head -n 1)
    [ -n "$found" ] && { echo "$found"; return 0; }
    (cd "$debs" && apt-get download "$1=$2" >/dev/null 2>&1) ||
        { echo "corpus: cannot download $1=$2 (apt-get download failed)" >&2; return 1; }
    found=$(ls "$debs/$1_"*.deb 2>/dev/null | head -n 1)
    [ -n "$found" ] && { echo "$found"; return 0; }
    echo "corpus: apt-get download $1=$2 left no .deb in $debs" >&2
    return 1
}

status=0
for pkg in $(fields | cut -d'|' -f2 | sort -u); do
    ver=$(fields | awk -F'|' -v p="$pkg" '$2 == p {print $3; exit}')
    deb=$(find_deb "$pkg" "$ver") || { status=1; continue; }
    dest="$out/extracted/$pkg"
    mkdir -p "$dest"
    # only the listed files that are not there with the right sum yet
    list=$(fields | awk -F'|' -v p="$pkg" '$2 == p {print $4 "|" $5}' | while IFS='|' read -r path sum; do
        f="$dest/$path"
        if [ ! -f "$f" ] || [ "$(sha256sum "$f" | cut -d' ' -f1)" != "$sum" ]; then
            printf '%s\n' "$path"
        fi
    done)
    if [ -n "$list" ]; then
        printf '%s\n' "$list" > "$out/want.$pkg"
        dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$dest" -T "$out/want.$pkg" ||
            { echo "corpus: extracting from $deb failed" >&2; status=1; }
        rm -f "$out/want.$pkg"
    fi
done
# every file present with its sum
fields | while IFS='|' read -r id pkg ver path sum; do
    f="$out/extracted/$pkg/$path"
    if [ ! -f "$f" ]; then
        echo "corpus: $id: $pkg $ver has no $path" >&2
        echo bad
    elif [ "$(sha256sum "$f" | cut -d' ' -f1)" != "$sum" ]; then
        echo "corpus: $id: $f: sha256 $(sha256sum "$f" | cut -d' ' -f1), PROVENANCE says $sum" >&2
        echo bad
    fi
done | grep -q bad && status=1
if [ $status -eq 0 ]; then
    n=$(fields | wc -l)
    echo "$n files" > "$out/READY"
    echo "corpus: $n meshes extracted and verified in $out/extracted"
fi
exit $status
