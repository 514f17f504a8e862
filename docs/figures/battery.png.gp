# sprawl-sim figure 'battery' of study 'battery' (results: /tmp/studies/battery/results.json)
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
-0.1 0.3807699359
-0.06 0.3872858453
-0.03 0.3954837823
0 0.3883643183
0.03 0.3825185897
-0.1 0.2373303078
-0.06 0.2593311995
-0.03 0.3008016554
0 0.3446303428
0.03 0.3429796086
-0.1 0.1513172052
-0.06 0.1533658523
-0.03 0.1914082722
0 0.2709825339
0.03 0.2763550801
EOD

# mean over the ok runs of each design point for battery.mass = 0.02 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
-0.1 0.3807699359 0.3805532699 0.3809236604 3 3 0
-0.06 0.3872858453 0.3872295147 0.3873843471 3 3 0
-0.03 0.3954837823 0.3951454694 0.3959807371 3 3 0
0 0.3883643183 0.3881575607 0.3885585539 3 3 0
0.03 0.3825185897 0.3820876994 0.3831963157 3 3 0
EOD

# mean over the ok runs of each design point for battery.mass = 0.06 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series1 << EOD
-0.1 0.2373303078 0.2343904207 0.2414011415 3 3 0
-0.06 0.2593311995 0.2531005943 0.2631310516 3 3 0
-0.03 0.3008016554 0.3005861717 0.3010026874 3 3 0
0 0.3446303428 0.3443982864 0.3447816708 3 3 0
0.03 0.3429796086 0.3427636179 0.3433130918 3 3 0
EOD

# mean over the ok runs of each design point for battery.mass = 0.1 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series2 << EOD
-0.1 0.1513172052 0.1505808035 0.1520732146 3 3 0
-0.06 0.1533658523 0.1515852141 0.1542722113 3 3 0
-0.03 0.1914082722 0.1912573299 0.1915926309 3 3 0
0 0.2709825339 0.2708639607 0.2710882028 3 3 0
0.03 0.2763550801 0.2655171151 0.2838388739 3 3 0
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
-0.03 0.3954837823
EOD

set title "Battery mass x position: speed - study 'battery' (45 runs, 0 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "battery position [m]   (battery.x, + forward of the body COM)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set arrow 1 from 0, graph 0 to 0, graph 1 nohead dt 2 lw 1.5 lc rgb '#888888'
set label 1 'body COM' at first 0, graph 0.97 offset 0.6,0 left tc rgb '#666666'
set label 2 "max 0.395 m/s at -0.03 m\nbattery.mass = 0.02 kg" at first -0.03, first 0.3954837823 offset 2.2,1.4 left front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 8.75
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "battery.mass = 0.02 kg", \
     $series1 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#d62728' title "battery.mass = 0.06 kg", \
     $series2 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#2ca02c' title "battery.mass = 0.1 kg", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
