# sprawl-sim figure 'battery' of study 'battery' (results: out/battery/results.json)
# Written by `sprawl plot`; restyle by editing this file and running `gnuplot <this file>` in its folder.
# The data below is also in battery.png.dat (plain tables, one gnuplot index per block).
set encoding utf8
if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {
  set terminal pngcairo size 1000,706 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
} else {
  set terminal png size 1000,706 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
}
set output "battery.png"

# design points whose ok runs are not all period-1
# columns: x mean_speed
$not_period1 << EOD
-0.1 0.3889034642
0.03 0.4321191467
-0.1 0.1537839532
-0.06 0.2452867789
0 0.3707650122
-0.1 0.08952169668
-0.06 0.1209183471
EOD

# mean over the ok runs of each design point for battery.mass = 0.02 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
-0.1 0.3889034642 0.3889021742 0.3889048501 3 3 0
-0.06 0.4238808138 0.4238734793 0.4238930102 3 3 1
-0.03 0.4357259276 0.4356827217 0.4357480687 3 3 1
0 0.4346222177 0.4346213466 0.4346230533 3 3 1
0.03 0.4321191467 0.431900539 0.4323953039 3 3 0
EOD

# mean over the ok runs of each design point for battery.mass = 0.06 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series1 << EOD
-0.1 0.1537839532 0.1536380481 0.1539083205 3 3 0
-0.06 0.2452867789 0.2452023195 0.2454079521 3 3 0
-0.03 0.3220599159 0.3220574997 0.3220612211 3 3 1
0 0.3707650122 0.3706897892 0.3708524903 3 3 0
EOD

# mean over the ok runs of each design point for battery.mass = 0.1 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series2 << EOD
-0.1 0.08952169668 0.08831432948 0.09037503252 3 3 0
-0.06 0.1209183471 0.1208076395 0.1211158811 3 3 0
-0.03 0.2100450471 0.2099231299 0.2102709008 3 3 1
EOD

# runs with status 'unstable', at their speed (0 if none was recorded)
# columns: x speed_shown speed_recorded series
$unstable << EOD
0.03 0.08671288547 0.08671288547 1 # unstable
0.03 0.07955609696 0.07955609696 2 # unstable
0 0.09796486107 0.09796486107 2 # unstable
0.03 0.08664456397 0.08664456397 1 # unstable
0.03 0.07983299797 0.07983299797 2 # unstable
0 0.09796449957 0.09796449957 2 # unstable
0.03 0.08687233976 0.08687233976 1 # unstable
0.03 0.07945017169 0.07945017169 2 # unstable
0 0.09796492865 0.09796492865 2 # unstable
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
-0.03 0.4357259276
EOD

set title "Battery mass x position: speed - study 'battery' (45 runs, 9 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "battery position [m]   (battery.x, + forward of the body COM)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set arrow 1 from 0, graph 0 to 0, graph 1 nohead dt 2 lw 1.5 lc rgb '#888888'
set label 1 'body COM' at first 0, graph 0.97 offset 0.6,0 left tc rgb '#666666'
set label 2 "max 0.436 m/s at -0.03 m\nbattery.mass = 0.02 kg" at first -0.03, first 0.4357259276 offset 2.2,1.4 left front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 8.75
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "battery.mass = 0.02 kg", \
     $series1 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#d62728' title "battery.mass = 0.06 kg", \
     $series2 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#2ca02c' title "battery.mass = 0.1 kg", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $unstable using 1:2 with points pt 2 ps 1.8 lw 2.5 lc rgb '#d62728' title 'unstable run (0: no speed)', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
