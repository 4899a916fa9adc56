"""The physics the truth and the mechanisation share, without the filters: WGS-84 and the Earth's
rates (earth), attitude (attitude), Beidou geometry (gnss), the strapdown mechanisation (sins)
and the truth trajectory of section 4 and Table 1 (trajectory).
"""
