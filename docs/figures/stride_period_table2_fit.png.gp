# sprawl-sim figure 'stride_period' of study 'stride_period_table2_fit' (results: out/results.json)
# Written by `sprawl plot`; restyle by editing this file and running `gnuplot <this file>` in its folder.
# The data below is also in stride_period_table2_fit.png.dat (plain tables, one gnuplot index per block).
set encoding utf8
if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {
  set terminal pngcairo size 1000,684 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
} else {
  set terminal png size 1000,684 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
}
set output "stride_period_table2_fit.png"

# design points whose ok runs are not all period-1
# columns: x mean_speed
$not_period1 << EOD
90 0.5928144969
100 0.5875115256
110 0.6007555345
120 0.6133524975
140 0.6151943467
150 0.6272833227
160 0.6800316777
170 0.7008409028
180 0.7330709925
EOD

# mean over the ok runs of each design point
# columns: gait.stride_period[ms] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
90 0.5928144969 0.5928094029 0.5928182834 3 3 0
100 0.5875115256 0.5875115066 0.5875115356 3 3 0
110 0.6007555345 0.6007486526 0.6007688249 3 3 0
120 0.6133524975 0.6132359515 0.6134150719 3 3 0
130 0.6160624267 0.6160591215 0.6160657252 3 3 1
140 0.6151943467 0.6150780104 0.6153104432 3 3 0
150 0.6272833227 0.6261264449 0.6278629768 3 3 0
160 0.6800316777 0.6760142317 0.6820489154 3 3 0
170 0.7008409028 0.6940007818 0.70617029 3 3 0
180 0.7330709925 0.7320708241 0.7342345778 3 3 0
EOD

# runs with status 'unstable', at their speed (0 if none was recorded)
# columns: x speed_shown speed_recorded series
$unstable << EOD
80 0.1613227336 0.1613227336 0 # unstable
190 0.06945347144 0.06945347144 0 # unstable
200 0.06685098217 0.06685098217 0 # unstable
80 0.1604632046 0.1604632046 0 # unstable
190 0.06949469413 0.06949469413 0 # unstable
200 0.06655182479 0.06655182479 0 # unstable
80 0.16082541 0.16082541 0 # unstable
190 0.06949463745 0.06949463745 0 # unstable
200 0.06682386343 0.06682386343 0 # unstable
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
180 0.7330709925
EOD

set title "Fig. 4: speed vs stride period - study 'stride_period_table2_fit' (39 runs, 9 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "stride period [ms]   (gait.stride_period)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set label 2 "max 0.733 m/s at 180 ms" at first 180, first 0.7330709925 offset -2.2,1.4 right front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 7.5
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "mean speed, ok runs", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $unstable using 1:2 with points pt 2 ps 1.8 lw 2.5 lc rgb '#d62728' title 'unstable run (0: no speed)', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
