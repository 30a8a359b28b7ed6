# The one style of every figure granular draws (compare/src/figures.cpp).
# Each figure's script DIR/figures/NAME.gp begins with `load 'style.gp'`;
# granular writes this file beside the scripts, so restyling every figure of
# a directory is one edit here followed by `gnuplot *.gp` in DIR/figures.
#
# Conventions: theory and closed forms are lines, measured data are points
# with their standard-error bars; a series keeps the same colour (linetype)
# in every figure of a directory; log axes are labelled in powers of ten.

set encoding utf8
set datafile separator ','
set datafile columnheaders
# NaN, in the tables or from a selection such as (strcol('method') eq 'md' ? column('e') : NaN),
# is a missing point: skipped, and lines of one series join across it.
set datafile missing NaN

# Both outputs of every figure: SVG for papers, PNG at 1.5x for slides.
# The legend's text is a size smaller than the rest (setting its font turns
# the key on: a figure without one unsets it after the terminal line).
terminal_svg = "set terminal svg size 900,600 dynamic enhanced font 'DejaVu Sans,14' linewidth 1.2 background rgb 'white'; set key font ',11'"
terminal_png = "set terminal pngcairo size 1350,900 enhanced font 'DejaVu Sans,20' linewidth 1.8 background rgb 'white'; set key font ',16'"

# Series colours: the Okabe-Ito palette (distinguishable with the common
# colour-vision deficiencies), filled symbols; linetype n+8 is the same
# colour with the open symbol (used for a second kind of point of series n).
set linetype 1 lc rgb '#0072B2' lw 2 pt 7 ps 1.5
set linetype 2 lc rgb '#D55E00' lw 2 pt 5 ps 1.3
set linetype 3 lc rgb '#009E73' lw 2 pt 9 ps 1.6
set linetype 4 lc rgb '#CC79A7' lw 2 pt 13 ps 1.6
set linetype 5 lc rgb '#E69F00' lw 2 pt 11 ps 1.6
set linetype 6 lc rgb '#56B4E9' lw 2 pt 15 ps 1.6
set linetype 7 lc rgb '#555555' lw 2 pt 7 ps 1.5
set linetype 8 lc rgb '#882255' lw 2 pt 5 ps 1.3
set linetype 9 lc rgb '#0072B2' lw 2 pt 6 ps 1.5
set linetype 10 lc rgb '#D55E00' lw 2 pt 4 ps 1.3
set linetype 11 lc rgb '#009E73' lw 2 pt 8 ps 1.6
set linetype 12 lc rgb '#CC79A7' lw 2 pt 12 ps 1.6
set linetype 13 lc rgb '#E69F00' lw 2 pt 10 ps 1.6
set linetype 14 lc rgb '#56B4E9' lw 2 pt 14 ps 1.6
set linetype 15 lc rgb '#555555' lw 2 pt 6 ps 1.5
set linetype 16 lc rgb '#882255' lw 2 pt 4 ps 1.3
set linetype cycle 16
# Error bars without serifs wider than the symbol.
set errorbars small

# Frame, grid and legend. The legend sits inside, in the corner each figure
# names as empty, with an opaque box so that it never hides data unseen.
set border 3 lw 1.2
set tics out nomirror
set mxtics
set mytics
set grid xtics ytics lc rgb '#dddddd' lw 1 dt 1
set key opaque box lc rgb '#bbbbbb' samplen 2 spacing 1.15 width 1 enhanced
set title enhanced
set xlabel enhanced
set ylabel enhanced
