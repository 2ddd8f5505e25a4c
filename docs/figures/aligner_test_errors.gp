# Word-boundary errors of lipmotion aligner evaluate. Restyle freely and redraw with: gnuplot aligner_test_errors.gp
set terminal pngcairo size 1200,480
set output 'aligner_test_errors.png'
set multiplot layout 1,2 title 'Word boundaries against the reference: 960 boundaries, 93.5% within 20 ms, 97.9% within 40 ms'
set key top left
set grid
set title 'Signed error (aligned - reference)'
set xlabel 'error (ms); the end bins hold all beyond +-200 ms'
set ylabel 'boundaries of the kind (%)'
set xrange [-210:210]
plot 'aligner_test_errors.dat' index 0 using 1:3 with histeps linewidth 2 linecolor rgb '#4477aa' title 'inner junctions', \
     '' index 0 using 1:2 with histeps linewidth 2 linecolor rgb '#ee6677' title 'first word start', \
     '' index 0 using 1:4 with histeps linewidth 2 linecolor rgb '#228833' title 'last word end'
set title 'Within a tolerance'
set xlabel 'tolerance (ms)'
set ylabel 'boundaries within the tolerance (%)'
set key bottom right
set xrange [0:200]
set yrange [0:100]
set arrow from 20, graph 0 to 20, graph 1 nohead dashtype 2
set arrow from 40, graph 0 to 40, graph 1 nohead dashtype 2
plot 'aligner_test_errors.dat' index 1 using 1:2 with lines linewidth 3 linecolor rgb 'black' title 'all', \
     '' index 1 using 1:4 with lines linewidth 2 linecolor rgb '#4477aa' title 'inner junctions', \
     '' index 1 using 1:3 with lines linewidth 2 linecolor rgb '#ee6677' title 'first word start', \
     '' index 1 using 1:5 with lines linewidth 2 linecolor rgb '#228833' title 'last word end'
unset multiplot
