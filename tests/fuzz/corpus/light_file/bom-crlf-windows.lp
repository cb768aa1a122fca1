# dome export
3

"my image 1.png"	0.1 0.2 0.9
C:\dome\capture\img2.jpg -0.5 0.5 0.7
  img3.tif +1e-1 -2.5E-1 8.0e-1
