4
img0.png 0 0 1
img1.png 0.5 0 0.8660254
img2.png -0.5 zero 0.8660254
img3.png 0 -0.7071068 0.7071068
