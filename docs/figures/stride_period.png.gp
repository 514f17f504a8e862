# sprawl-sim figure 'stride_period' of study 'stride_period' (results: /tmp/studies/stride_period/results.json)
# Written by `sprawl plot`; restyle by editing this file and running `gnuplot <this file>` in its folder.
# The data below is also in stride_period.png.dat (plain tables, one gnuplot index per block).
set encoding utf8
if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {
  set terminal pngcairo size 1000,684 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
} else {
  set terminal png size 1000,684 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
}
set output "stride_period.png"

# design points whose ok runs are not all period-1
# columns: x mean_speed
$not_period1 << EOD
80 0.3459013336
90 0.3935226189
100 0.4236158843
110 0.4439445939
120 0.5056026294
130 0.458240024
140 0.439642527
150 0.4377794512
160 0.4306777286
170 0.4247205917
180 0.3870529892
190 0.3106572576
200 0.3064551395
EOD

# mean over the ok runs of each design point
# columns: gait.stride_period[ms] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
80 0.3459013336 0.3457628209 0.3459794027 3 3 0
90 0.3935226189 0.3923178893 0.394221224 3 3 0
100 0.4236158843 0.4233873535 0.4237362296 3 3 0
110 0.4439445939 0.4437459318 0.4440546517 3 3 0
120 0.5056026294 0.484693458 0.5193534163 3 3 0
130 0.458240024 0.4528392503 0.4640930356 3 3 0
140 0.439642527 0.4392903588 0.440035537 3 3 0
150 0.4377794512 0.4334498543 0.4406513386 3 3 0
160 0.4306777286 0.424174309 0.4352608809 3 3 0
170 0.4247205917 0.4221927566 0.4264279467 3 3 0
180 0.3870529892 0.3867932134 0.3873314234 3 3 0
190 0.3106572576 0.3098319481 0.3111378697 3 3 0
200 0.3064551395 0.2972876898 0.316287596 3 3 0
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
120 0.5056026294
EOD

set title "Fig. 4: speed vs stride period - study 'stride_period' (39 runs, 0 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "stride period [ms]   (gait.stride_period)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set label 2 "max 0.506 m/s at 120 ms" at first 120, first 0.5056026294 offset 2.2,1.4 left front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 7.5
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "mean speed, ok runs", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
