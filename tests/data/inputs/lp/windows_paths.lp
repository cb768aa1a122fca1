4
C:\caps\img0.png 0 0 1
C:\caps\img1.png 0.5 0 0.8660254
/mnt/dome/caps/img2.png -0.5 0 0.8660254
D:/rti/img3.png 0 -0.7071068 0.7071068
