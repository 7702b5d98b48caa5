(define (problem BLOCKS-5)   ; upper case on purpose: names are case-insensitive
  (:domain BLOCKS)
  (:objects A B C D E)
  (:INIT (CLEAR E) (ON E D) (ON D C) (ON C B) (ON B A) (ONTABLE A) (HANDEMPTY))
  (:goal (AND (ON A B) (ON B C) (ON C D) (ON D E))))
