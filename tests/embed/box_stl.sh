# tests/embed/box_stl.sh — box_stl FILE X0 Y0 Z0 X1 Y1 Z1: an axis-aligned box as an
# ASCII STL, outward (counter-clockwise seen from outside); sourced by test_embed.sh.
box_stl() {
  awk -v x0="$2" -v y0="$3" -v z0="$4" -v x1="$5" -v y1="$6" -v z1="$7" 'BEGIN {
    X[0] = x0; X[1] = x1; Y[0] = y0; Y[1] = y1; Z[0] = z0; Z[1] = z1
    # the six faces, each as four corners ijk in counter-clockwise order from outside
    n = split("000 001 011 010  100 110 111 101  000 100 101 001  010 011 111 110  000 010 110 100  001 101 111 011", q, " ")
    print "solid box"
    for (f = 0; f < 6; f++) {
      for (t = 0; t < 2; t++) {
        print "  facet normal 0 0 0"; print "    outer loop"
        split(q[4 * f + 1] " " q[4 * f + 2 + t] " " q[4 * f + 3 + t], c, " ")
        for (v = 1; v <= 3; v++)
          printf "      vertex %s %s %s\n", X[substr(c[v], 1, 1)], Y[substr(c[v], 2, 1)], Z[substr(c[v], 3, 1)]
        print "    endloop"; print "  endfacet"
      }
    }
    print "endsolid box"
  }' > "$1"
}
