; expect: error 3:1 the file is empty: expected `(define (domain NAME) ...)`
; nothing but a comment
