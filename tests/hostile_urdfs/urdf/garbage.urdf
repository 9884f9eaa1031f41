<robot name='arm'><link name='base'>
<<< not xml at all
