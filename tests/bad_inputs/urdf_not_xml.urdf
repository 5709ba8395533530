<robot name='x'><link name="palm"/>
