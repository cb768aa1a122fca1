2
sub/dir/a.png 0 0 1
../b.png 0.5 0 0.5
# trailing comment