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
-0.03 0.5179183522
0 0.5207520865
0.03 0.5203532
-0.1 0.3478145629
-0.06 0.4182532229
-0.1 0.2229757278
-0.03 0.4058633285
EOD

# mean over the ok runs of each design point for battery.mass = 0.02 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
-0.1 0.5054007751 0.5054007751 0.5054007752 3 3 1
-0.06 0.5092467475 0.5092467445 0.5092467525 3 3 1
-0.03 0.5179183522 0.5178496487 0.5179608878 3 3 0
0 0.5207520865 0.5206068358 0.5208648798 3 3 0
0.03 0.5203532 0.5194768051 0.5214112721 3 3 0
EOD

# mean over the ok runs of each design point for battery.mass = 0.06 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series1 << EOD
-0.1 0.3478145629 0.3476996088 0.3479218201 3 3 0
-0.06 0.4182532229 0.4182253301 0.4182721627 3 3 0
-0.03 0.4691036918 0.4691036905 0.4691036938 3 3 1
0 0.5091418471 0.5091363608 0.5091528187 3 3 1
EOD

# mean over the ok runs of each design point for battery.mass = 0.1 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series2 << EOD
-0.1 0.2229757278 0.2226425882 0.2232153209 3 3 0
-0.06 0.3191881787 0.3191765582 0.3192113742 3 3 1
-0.03 0.4058633285 0.403419802 0.4071106584 3 3 0
EOD

# runs with status 'unstable', at their speed (0 if none was recorded)
# columns: x speed_shown speed_recorded series
$unstable << EOD
0.03 0.03343592288 0.03343592288 1 # unstable
0.03 0.0267904463 0.0267904463 2 # unstable
0 0.04425291063 0.04425291063 2 # unstable
0.03 0.03336547972 0.03336547972 1 # unstable
0.03 0.02699663764 0.02699663764 2 # unstable
0 0.04425297156 0.04425297156 2 # unstable
0.03 0.03352201699 0.03352201699 1 # unstable
0.03 0.02694935285 0.02694935285 2 # unstable
0 0.04425498772 0.04425498772 2 # unstable
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
0 0.5207520865
EOD

set title "Battery mass x position: speed - study 'battery' (45 runs, 9 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "battery position [m]   (battery.x, + forward of the body COM)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set arrow 1 from 0, graph 0 to 0, graph 1 nohead dt 2 lw 1.5 lc rgb '#888888'
set label 1 'body COM' at first 0, graph 0.97 offset 0.6,0 left tc rgb '#666666'
set label 2 "max 0.521 m/s at 0 m\nbattery.mass = 0.02 kg" at first 0, first 0.5207520865 offset -2.2,1.4 right front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 8.75
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "battery.mass = 0.02 kg", \
     $series1 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#d62728' title "battery.mass = 0.06 kg", \
     $series2 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#2ca02c' title "battery.mass = 0.1 kg", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $unstable using 1:2 with points pt 2 ps 1.8 lw 2.5 lc rgb '#d62728' title 'unstable run (0: no speed)', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
